# Quadcopter rate loop: flexible VRFT, C1 = rho, Td(k, z) = k (1-a1)^2/(z-a1)^2 with
# a1 = (1 + e^(-T/T_m))/2 and L = Td^2/Td(1)^2 (the default prefilter of method flexible).
method     = flexible
controller = p
reference  = quadcopter_rate
quad.t_m_s = 0.0136
quad.ts_s  = 0.0041
columns.u  = u            # the rate-loop command
columns.y  = rate         # the measured roll rate
