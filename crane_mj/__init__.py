"""crane_mj: a MuJoCo replica of Gavrilov's (2016) crane seismic test rig."""
