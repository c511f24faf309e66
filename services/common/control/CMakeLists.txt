# Targets of services/common/control are added here.
