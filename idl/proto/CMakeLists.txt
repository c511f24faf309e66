# Targets of idl/proto are added here.
