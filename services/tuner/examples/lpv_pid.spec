# LPV PID (error-multiplying velocity form, Q = 1 - z^-1, n = 3) with f = {1, p} (LPV case 1).
method     = lpv
controller = lpv_pid
lpv.basis_degree = 1
reference  = explicit
td.num     = 0.0615 0.047355     # 0.0615 (z + 0.77)
td.den     = 1 -1.34 0.4489      # (z - 0.67)^2
columns.p  = p
