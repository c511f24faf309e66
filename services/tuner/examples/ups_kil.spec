# UPS inductor-current gain K_iL by feedback-path VRFT: u = r - K i_L, Td = T_diL (L = Td^2).
method     = feedback
controller = feedback_gain
reference  = ups_current
ups.p0     = 0.85
ups.y0_s   = 0.2
columns.y  = i_l
