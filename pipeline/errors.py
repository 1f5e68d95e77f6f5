"""Errors the pipeline raises for bad input: each names the file, field or parameter."""


class PipelineError(Exception):
    """Base class: a problem the user can fix, reported without a traceback by the CLI."""


class ParamError(PipelineError):
    """A key or value in params.yaml (or a CLI option) that does not fit."""

    def __init__(self, key: str, problem: str, source: str = "params.yaml"):
        self.key = key
        self.problem = problem
        self.source = source
        super().__init__(f"{source}: parameter '{key}': {problem}")


class DataError(PipelineError):
    """A data file whose contents do not fit the expected schema."""

    def __init__(self, path, problem: str, row: int | None = None, column: str | int | None = None):
        self.path = str(path)
        self.row = row
        self.column = column
        where = []
        if row is not None:
            where.append(f"row {row}")
        if column is not None:
            where.append(f"column {column}")
        loc = f" ({', '.join(where)})" if where else ""
        super().__init__(f"{self.path}{loc}: {problem}")
