# Targets of services/recorder are added here.
