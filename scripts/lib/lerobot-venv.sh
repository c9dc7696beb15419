# The cached lerobot venv, shared by scripts/lerobot-roundtrip and scripts/benchmark (sourced,
# not run). The caller defines `skip MESSAGE` (what to do when no Python or no PyPI can be
# had: a loud SKIPPED and exit 0 for a test, an error for the benchmark) and may set
# SIMPLE_LEROBOT_VENV and SIMPLE_LEROBOT_PYTHON; after `lerobot_venv`, $venv is the venv's
# folder, with lerobot[dataset,diffusion]==0.6.1 (Python 3.12) or lerobot==0.4.4 (Python 3.11) and
# accelerate (lerobot-train's dependency) installed once.
#
#   SIMPLE_LEROBOT_VENV   the venv's folder [~/.cache/simple-bimanual/lerobot-VERSION-pyX.Y];
#                         other tools of the project (python/) may share it
#   SIMPLE_LEROBOT_PYTHON the interpreter to build it with [python3.12, else python3.11]

lerobot_venv() {
  # The interpreter and the lerobot it can take.
  find_python() {
    if [[ -n "${SIMPLE_LEROBOT_PYTHON:-}" ]]; then echo "$SIMPLE_LEROBOT_PYTHON"; return; fi
    local c
    # pyenv's shims answer to python3.12 even where it is not selected, and then fail: each
    # candidate is run, not only looked up.
    for c in "$(pyenv root 2>/dev/null || echo /nonexistent)"/versions/3.12*/bin/python3.12 \
             "$HOME"/.pyenv/versions/3.12*/bin/python3.12 python3.12 /usr/bin/python3.11 python3.11; do
      if "$c" -c 'import sys' >/dev/null 2>&1; then command -v "$c"; return; fi
    done
  }
  apt_install() {
    command -v apt-get >/dev/null 2>&1 || return 1
    if [[ $(id -u) -eq 0 ]]; then sudo=(); else sudo=(sudo); fi
    echo "lerobot venv: installing $*" >&2
    "${sudo[@]}" apt-get update -qq &&
      DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "$@" >&2
  }
  python=$(find_python || true)
  if [[ -z "$python" ]]; then
    # Debian 12's Python is 3.11.
    apt_install python3 python3-venv || true
    python=$(find_python || true)
  fi
  [[ -n "$python" ]] || skip "no Python 3.12 or 3.11 found (set SIMPLE_LEROBOT_PYTHON)"
  pyver=$("$python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
  case "$pyver" in
    # [diffusion]: diffusers, which lerobot's Diffusion Policy needs (the benchmark's).
    3.12|3.13) spec="lerobot[dataset,diffusion]==0.6.1"; lerobot_version=0.6.1 ;;
    3.11|3.10) spec="lerobot==0.4.4"; lerobot_version=0.4.4 ;;
    *) skip "Python $pyver at $python takes no lerobot with the v3.0 format (3.10 or newer)" ;;
  esac
  venv="${SIMPLE_LEROBOT_VENV:-$HOME/.cache/simple-bimanual/lerobot-$lerobot_version-py$pyver}"
  echo "lerobot venv: $spec on Python $pyver ($python), venv $venv" >&2

  local need='import lerobot, accelerate'
  [[ $lerobot_version == 0.6.1 ]] && need='import lerobot, accelerate, diffusers'
  if ! "$venv/bin/python" -c "$need" >/dev/null 2>&1; then
    # Installed once into the venv (made if missing; an existing one, perhaps shared, is added
    # to, never removed).
    # A lookup of the one package we install: is PyPI reachable at all?
    if ! "$python" -c 'import urllib.request; urllib.request.urlopen("https://pypi.org/simple/lerobot/", timeout=30)' \
        >/dev/null 2>&1; then
      skip "PyPI (https://pypi.org) cannot be reached to install $spec"
    fi
    # Debian's Python needs python3-venv for `-m venv` (ensurepip).
    if ! "$python" -c 'import ensurepip' >/dev/null 2>&1; then
      apt_install "python$pyver-venv"
    fi
    if [[ ! -x "$venv/bin/python" ]]; then
      mkdir -p "$(dirname "$venv")"
      "$python" -m venv "$venv"
    fi
    start=$(date +%s)
    # accelerate: lerobot-train's dependency (lerobot[training]) for the --train smoke run.
    nice "$venv/bin/pip" install --quiet --disable-pip-version-check "$spec" "accelerate==1.16.0" >&2
    echo "lerobot venv: installed $spec in $(( $(date +%s) - start )) s ($(du -sh "$venv" | cut -f1))" >&2
  fi
}
