"""The lab notebook: one-off studies behind the findings in ``docs/``, outside the package.

Each is ``python -m studies.<name>`` from a checkout (``--help`` says what it measures), and the
docs page that reports its finding names the command and the results file it wrote. They use
the installed package like any user code; nothing in ``objnav_env`` imports them.
"""
