#!/usr/bin/env bash
# Cross-compile the float32 generated steps and the example firmware for a Cortex-M4F.
# Installs Debian's gcc-arm-none-eabi and libnewlib-arm-none-eabi when missing (as root).
# Usage: firmware/build.sh [OUT_DIR]   (default build/firmware)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
out="${1:-$root/build/firmware}"
gen="$root/generated"

if ! command -v arm-none-eabi-gcc >/dev/null 2>&1 || [ ! -d /usr/lib/arm-none-eabi/newlib ]; then
    if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "firmware: installing gcc-arm-none-eabi libnewlib-arm-none-eabi" >&2
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            gcc-arm-none-eabi libnewlib-arm-none-eabi >/dev/null
    else
        echo "firmware: arm-none-eabi-gcc missing: apt-get install gcc-arm-none-eabi" \
             "libnewlib-arm-none-eabi" >&2
        exit 2
    fi
fi

CC=arm-none-eabi-gcc
ARCH=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
CFLAGS=(-std=c99 -O2 -ffp-contract=fast -Wall -Wextra -Werror -pedantic -Wdouble-promotion -Wfloat-conversion
        -ffunction-sections -fdata-sections -fstack-usage)
mkdir -p "$out"

declare -A CTRL=([seff_spring]=CTRL_SEFF_SPRING [seff_voigt]=CTRL_SEFF_VOIGT [bic]=CTRL_BIC)
for name in seff_spring seff_voigt bic; do
    obj="$out/$name"
    mkdir -p "$obj"
    # the step alone (for the flash / RAM figures)
    for src in "$gen/${name}_f32.c" "$gen/${name}_f32_api.c"; do
        "$CC" "${ARCH[@]}" "${CFLAGS[@]}" -I "$gen" -c "$src" \
            -o "$obj/$(basename "${src%.c}").o"
    done
    # the example firmware for the QEMU mps2-an386 board
    for src in example.c startup_m4.c board_qemu.c semihost.c; do
        "$CC" "${ARCH[@]}" "${CFLAGS[@]}" "-D${CTRL[$name]}" -I "$gen" -I "$here" \
            -c "$here/$src" -o "$obj/${src%.c}.o"
    done
    "$CC" "${ARCH[@]}" -nostartfiles --specs=nano.specs -T "$here/mps2_an386.ld" \
        -Wl,--gc-sections -Wl,--print-memory-usage \
        -o "$out/$name.elf" "$obj"/*.o -lc -lgcc > "$out/$name.mem"
    echo "$out/$name.elf"
done
