#!/usr/bin/env python
"""Evaluate a policy and print the paper's metrics: ``python evaluate.py --help`` (the
installed ``objnav-evaluate``).

The command lives in :mod:`objnav_env.pipelines.evaluate`; this file keeps the layout's
``python evaluate.py`` working from a checkout.
"""

from objnav_env.pipelines._launch import evaluate as main

if __name__ == "__main__":
    main()
