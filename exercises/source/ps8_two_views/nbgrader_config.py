"""nbgrader settings: `nbgrader validate` here lists failing self-checks."""

c = get_config()  # noqa: F821 - nbgrader provides get_config
c.Validator.validate_all = True
