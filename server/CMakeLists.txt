# Filled in by the service and case-I/O modules.
