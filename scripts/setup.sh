# Set up (once) and activate the project's virtual environment, `.venv`.
# Source it:   source scripts/setup.sh
# It installs PyTorch's CPU build first (scripts/install_torch.sh: torch==2.13.0 from PyTorch's CPU wheel index, or
# from pip's own index where that one is unreachable; set SB3_MAC_TORCH to pick another, e.g. SB3_MAC_TORCH="torch"
# on a GPU machine), then this project in editable mode with its test extra, its mujoco extra (the MuJoCo robots,
# whose tests need it: they fail, not skip, without it) and its cluster extra (Ray, for --executor ray and its tests). Re-sourcing it is cheap.
_sb3_mac_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
_sb3_mac_setup() {
    local venv="$_sb3_mac_root/.venv"
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv" || return 1
    fi
    # shellcheck disable=SC1091
    . "$venv/bin/activate" || return 1
    if [ ! -f "$venv/.sb3_mac_installed" ] || [ "$_sb3_mac_root/pyproject.toml" -nt "$venv/.sb3_mac_installed" ]; then
        echo "installing PyTorch (CPU) and sb3-mac into .venv: a few minutes"
        python -m pip install --quiet --upgrade pip || return 1
        bash "$_sb3_mac_root/scripts/install_torch.sh" || return 1
        python -m pip install --quiet -e "$_sb3_mac_root[test,mujoco,cluster]" || return 1
        touch "$venv/.sb3_mac_installed"
    fi
}
_sb3_mac_setup
