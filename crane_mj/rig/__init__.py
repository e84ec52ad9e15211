"""The rig model: parameters, identification, cord law, variants, MJCF, callback, compiled rig."""
