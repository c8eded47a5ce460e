#!/usr/bin/env bash
# Install what the figures need (idempotent): Debian's DejaVu fonts, read by plotters through
# ab_glyph (metrics/src/plot.rs). A second run only checks.
set -euo pipefail
FONT=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
if [ -f "$FONT" ]; then
  echo "[setup_plotting] $FONT present"
  exit 0
fi
echo "[setup_plotting] installing fonts-dejavu-core"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq fonts-dejavu-core
[ -f "$FONT" ] || { echo "[setup_plotting] ERROR: $FONT still missing after install" >&2; exit 1; }
