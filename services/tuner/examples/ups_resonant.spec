# UPS voltage loop: resonant controller with 4 poles, Td = k z (z-z0)^2/(z-p0)^4 (unit gain and
# zero phase at 60 Hz), zeros checked (the UPS thesis rejects zeros outside the unit circle or with
# negative real part).
method     = standard
controller = resonant
resonant.poles = 4
resonant.f0_hz = 60
resonant.fs_hz = 21600
reference  = ups
ups.p0     = 0.60
columns.y  = v_out
options.reject_bad_zeros = true
