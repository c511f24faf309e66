# Quadcopter lateral-velocity loop: standard VRFT of a PI with T3d from Annex A (5 % overshoot).
method     = standard
controller = pi
reference  = quadcopter_velocity
quad.overshoot_percent = 5
prefilter  = unity        # L = 1: on this slow outer loop Td(1-Td) can give an unstable PI
