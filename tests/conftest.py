"""Shared test set-up: keep torch to one thread (the CPU is shared; the models here are tiny)."""

import torch as th

th.set_num_threads(1)
