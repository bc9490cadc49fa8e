"""An independent reference for checking the MuJoCo models: the thesis'
rigid-body equations integrated in numpy (no MuJoCo)."""
