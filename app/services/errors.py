"""What the services raise besides tlac_core's ConfigError and StoreError."""

__all__ = ["BaselineMissing"]


class BaselineMissing(Exception):
    """The baseline runs of the case set are not (all) in the store yet."""

    def __init__(self, missing: int, total: int):
        super().__init__(f"{missing} of {total} baseline runs are missing")
        self.missing, self.total = missing, total
