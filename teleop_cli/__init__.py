"""What every command of the project shares: how it ends, its output to a reader that may have
gone (`output`) and SIGINT/SIGTERM (`signals`); how it starts, a parser whose errors are
exceptions (`parser`, `errors`: `UsageError`, `EXIT_USAGE`) and a pydantic configuration model as
the command line and TOML file (`model_cli`, with `flags`, a field's flag, `tree`, nested
models as tables, and `toml_file`)."""
