# Targets of services/common/transport are added here.
