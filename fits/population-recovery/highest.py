"""The index of the particle with the highest centre in an xyz aggregate file
(the first on ties), as the ensemble's "highest" probe picks it.
Usage: highest.py FILE.xyz"""
import sys


def highest(xyz):
    z = [float(line.split(",")[2]) for line in open(xyz).read().splitlines()[1:] if line and not line.startswith("#")]
    return max(range(len(z)), key=lambda i: (z[i], -i))


if __name__ == "__main__":
    print(highest(sys.argv[1]))
