# The log of every run (and of every sweep job): the console shows one line per warning or error
# and the run's summary line; the run folder's mirrorsim.log gets those and every INFO record
# with its time: the phases and their durations, the summary (mirrorsim/outputs/logs.py).
version: 1
formatters:
  timed:
    format: "[%(asctime)s][%(levelname)s] %(message)s"
handlers:
  console:
    (): mirrorsim.outputs.logs.ConsoleHandler
  file:
    class: logging.FileHandler
    formatter: timed
    filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    encoding: utf-8
root:
  level: INFO
  handlers: [console, file]
disable_existing_loggers: false
