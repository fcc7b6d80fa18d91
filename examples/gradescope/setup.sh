#!/bin/bash
# Gradescope's setup.sh for a litmus-graded assignment: run once, as root, when Gradescope builds
# the autograder's image (Ubuntu). Zip this folder's files (not the folder) with a litmus binary
# built for that Ubuntu (`cargo build --release`, target/release/litmus) and your assignment:
#
#   autograder.zip: setup.sh  run_autograder  litmus  assignment.toml
#
# Gradescope unpacks the zip into /autograder/source. Set AUTOGRADER and PREFIX to try it
# elsewhere (tests/drivers/grade_class.rs runs it on a fake /autograder tree).
set -euo pipefail
root=${AUTOGRADER:-/autograder}
prefix=${PREFIX:-/usr/local}

# litmus renders on the CPU with Mesa's lavapipe: the Vulkan loader and the driver.
apt-get install -y --no-install-recommends libvulkan1 mesa-vulkan-drivers

install -D -m 755 "$root/source/litmus" "$prefix/bin/litmus"
"$prefix/bin/litmus" info > /dev/null
