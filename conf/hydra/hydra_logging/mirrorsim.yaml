# Hydra's own log lines, minus one line per launched job (a 1100-job sweep would print 1100):
# the sweep's progress bar and its report say what happened. Warnings still show.
version: 1
formatters:
  simple:
    format: "[%(asctime)s][HYDRA] %(message)s"
handlers:
  console:
    class: logging.StreamHandler
    formatter: simple
    stream: ext://sys.stderr
root:
  level: INFO
  handlers: [console]
loggers:
  hydra._internal.core_plugins.basic_launcher:
    level: WARNING
  hydra_plugins.hydra_joblib_launcher._core:
    level: WARNING
  hydra_plugins.hydra_submitit_launcher.submitit_launcher:
    level: WARNING
  hydra_plugins.hydra_ray_launcher._core:
    level: WARNING
disable_existing_loggers: false
