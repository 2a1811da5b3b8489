"""``python -m sb3_mac.enjoy``: the entry point of :mod:`sb3_mac.zoo.enjoy`."""

from sb3_mac.zoo.enjoy import cli

if __name__ == "__main__":
    cli()
