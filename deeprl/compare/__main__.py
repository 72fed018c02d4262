"""``python -m deeprl.compare``: the command line (:mod:`deeprl.compare.command`)."""

from deeprl.compare.command import main

main()
