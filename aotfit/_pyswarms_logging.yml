# Logging config handed to pyswarms through LOG_CFG while aotfit runs a swarm:
# incremental, so it changes no handler and writes no report.log.
version: 1
incremental: true
