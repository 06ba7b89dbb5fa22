"""The error a user's input or environment causes, at every layer of gaitlab."""


class UserError(ValueError):
    """Bad input from the user: reported as one line, with a non-zero exit."""
