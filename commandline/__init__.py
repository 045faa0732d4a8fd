"""What every command-line tool of the project shares: a parser whose errors are exceptions, the
flags of a pydantic configuration model generated from its fields, the TOML configuration file
(`--config FILE`, `--print-config`) and the console scripts' lookup.

Modules: ``errors`` (the exception tree, `EXIT_USAGE`), ``parser`` (`ArgumentParser`),
``flags`` (`Flag`, a field's command-line form), ``model_cli`` (`ModelCommandLine`: a model's
parser, its TOML file and its one-line errors), ``toml_file`` (read and write), ``scripts``
(`console_script`).
"""

from commandline.errors import EXIT_USAGE, CommandLineError, UsageError
from commandline.flags import Flag
from commandline.model_cli import ModelCommandLine, Parsed
from commandline.parser import ArgumentParser

__all__ = [
    "EXIT_USAGE",
    "ArgumentParser",
    "CommandLineError",
    "Flag",
    "ModelCommandLine",
    "Parsed",
    "UsageError",
]
