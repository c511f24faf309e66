# Instrumental variables from two trials (give --data A.csv --iv-data B.csv).
method     = iv
controller = pi
reference  = explicit
td.num     = 0.4
td.den     = 1 -0.6
