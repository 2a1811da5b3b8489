"""``python -m sb3_mac.train``: the entry point of :mod:`sb3_mac.zoo.train`."""

from sb3_mac.zoo.train import cli

if __name__ == "__main__":
    cli()
