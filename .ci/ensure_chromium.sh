# Source from .ci/run before the tests: `. "$repo/.ci/ensure_chromium.sh"`.
# tests/figures/test_replay_browser.py needs a headless Chromium; install Debian's
# `chromium` through apt-get when none is on the PATH. Never fails CI by itself: if
# the install is impossible, the browser test skips and prints why.
if ! command -v chromium >/dev/null 2>&1 && ! command -v chromium-browser >/dev/null 2>&1 \
   && [ -z "${ARMLAB_CHROMIUM:-}" ]; then
  if command -v apt-get >/dev/null 2>&1; then
    _as_root=""
    if [ "$(id -u)" -ne 0 ]; then
      if command -v sudo >/dev/null 2>&1; then _as_root="sudo -n"; else _as_root="false"; fi
    fi
    echo "ci: installing chromium (apt-get)"
    _apt_install() {
      DEBIAN_FRONTEND=noninteractive $_as_root apt-get install -y -qq \
        --no-install-recommends chromium >/dev/null
    }
    _apt_install || { $_as_root apt-get update -qq >/dev/null && _apt_install; } \
      || echo "ci: could not install chromium; the browser test will skip" >&2
    unset -f _apt_install
    unset _as_root
  else
    echo "ci: no apt-get and no Chromium; the browser test will skip" >&2
  fi
fi
