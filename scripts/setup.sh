# Set up (once) and activate the project's virtual environment, `.venv`.
# Source it:   source scripts/setup.sh
# It installs PyTorch's CPU build first (torch==2.13.0; set SB3_MAC_TORCH to
# pick another, e.g. SB3_MAC_TORCH="torch" on a GPU machine), then this project
# in editable mode with its test extra. Re-sourcing it is cheap.
_sb3_mac_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
_sb3_mac_setup() {
    local venv="$_sb3_mac_root/.venv"
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv" || return 1
    fi
    # shellcheck disable=SC1091
    . "$venv/bin/activate" || return 1
    if [ ! -f "$venv/.sb3_mac_installed" ] || [ "$_sb3_mac_root/pyproject.toml" -nt "$venv/.sb3_mac_installed" ]; then
        python -m pip install --quiet --upgrade pip || return 1
        python -m pip install --quiet "${SB3_MAC_TORCH:-torch==2.13.0}" || return 1
        python -m pip install --quiet -e "$_sb3_mac_root[test]" || return 1
        touch "$venv/.sb3_mac_installed"
    fi
}
_sb3_mac_setup
