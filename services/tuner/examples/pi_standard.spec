# Standard VRFT of a PI (quadcopter-thesis form rho + varrho z/(z-1)) for an explicit Td.
method     = standard
controller = pi
reference  = explicit
td.num     = 0.4          # Td(z) = 0.4/(z - 0.6), positive powers of z, highest first
td.den     = 1 -0.6
prefilter  = td_one_minus_td
