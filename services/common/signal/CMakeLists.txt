# Targets of services/common/signal are added here.
