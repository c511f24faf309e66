# Targets of services/controller are added here.
