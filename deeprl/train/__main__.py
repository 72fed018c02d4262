"""``python -m deeprl.train``: the command line (:mod:`deeprl.train.command`)."""

from deeprl.train.command import main

main()
