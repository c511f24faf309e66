# Targets of services/tuner are added here.
