"""The rig's MJCF files (crane_rig.xml, scene.xml), shipped as package data."""
