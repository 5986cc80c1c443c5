#!/bin/sh
# /init of the vcan test VM: mount, load the CAN modules, create vcan0/vcan1, run the payload,
# report its exit code (console marker + isa-debug-exit port 0xf4), power off.
export PATH=/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin
export HOME=/tmp TMPDIR=/tmp GTEST_COLOR=no
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
mkdir -p /dev/shm && mount -t tmpfs shm /dev/shm

report() {  # report RC: the marker is what the host trusts; the port makes qemu exit at once
  echo; echo "VCAN-VM-RESULT: $1"  # own line: the console may hold a partial line
  printf "\\$(printf %03o "$1")" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
  poweroff -f
}

for m in $(cat /lib/modules/order); do
  insmod /lib/modules/$m.ko || { echo "vcan-vm: insmod $m failed"; report 125; }
done
ip link set lo up
for i in vcan0 vcan1; do
  ip link add dev $i type vcan && ip link set $i up || { echo "vcan-vm: cannot create $i"; report 125; }
done

if [ ! -f /payload/run.sh ]; then
  echo "vcan-vm: no /payload/run.sh in the payload"
  report 126
fi
cd /payload
sh /payload/run.sh
report $?
