# Install PyTorch into the active environment (scripts/setup.sh runs it inside .venv):
#
#   bash scripts/install_torch.sh
#
# - SB3_MAC_TORCH set (e.g. SB3_MAC_TORCH="torch" on a GPU machine): exactly that, from pip's own index.
# - Otherwise the CPU build, torch==2.13.0, from PyTorch's CPU wheel index (SB3_MAC_TORCH_INDEX, default
#   https://download.pytorch.org/whl/cpu), with a short timeout and no retries. Where that index is unreachable
#   (a machine with only a package mirror), the plain torch==2.13.0 from pip's own index instead: the mirror's
#   build, which on Linux from PyPI itself is the CUDA one (the torch.version.cuda printed at the end tells).
# It ends by printing what was installed: torch.__version__ and torch.version.cuda (None for a CPU build).
set -u
torch_version="2.13.0"
index="${SB3_MAC_TORCH_INDEX:-https://download.pytorch.org/whl/cpu}"

reachable() {  # whether the index answers for torch within 5 s (honours http(s)_proxy as pip does)
    python - "$1" <<'EOF'
import sys
import urllib.request

try:
    urllib.request.urlopen(sys.argv[1].rstrip("/") + "/torch/", timeout=5).close()
except Exception:  # any reason it does not answer
    sys.exit(1)
EOF
}

if [ -n "${SB3_MAC_TORCH:-}" ]; then
    python -m pip install --quiet "$SB3_MAC_TORCH" || exit 1
elif reachable "$index"; then
    if ! python -m pip install --quiet --timeout 10 --retries 0 --index-url "$index" "torch==$torch_version"; then
        echo "could not install torch==$torch_version from $index: installing it from pip's own index instead"
        python -m pip install --quiet "torch==$torch_version" || exit 1
    fi
else
    echo "PyTorch's CPU index ($index) is unreachable: installing torch==$torch_version from pip's own index"
    python -m pip install --quiet "torch==$torch_version" || exit 1
fi
python - <<'EOF' || exit 1
import warnings

warnings.filterwarnings("ignore", message="Failed to initialize NumPy")  # numpy comes with sb3-mac, just after
import torch

build = "the CPU build" if torch.version.cuda is None else "a CUDA build"
print(f"installed torch {torch.__version__}, torch.version.cuda {torch.version.cuda} ({build})")
EOF
