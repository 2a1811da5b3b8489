"""``python -m sb3_mac.plots``: the entry point of :mod:`sb3_mac.zoo.plots`."""

from sb3_mac.zoo.plots import main

if __name__ == "__main__":
    main()
