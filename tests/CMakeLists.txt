# Targets of tests are added here.
