# Targets of services/plantsim are added here.
