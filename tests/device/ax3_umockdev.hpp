// The AX3 as the kernel presents it, for umockdev testbeds (tests/device and tests/ui): USB
// device 04d8:0057 with serial CWA40123, its CDC-ACM interface with the tty child ttyACM0 (an
// umockdev pty: serve its master side with the emulated AX3, axivity_emulator.hpp), and its
// mass-storage interface with the disk sdc and its partition sdc1. The drive's mount is a mount
// table written to disk ($ICOCAL_MOUNT_TABLE, see axivity::mountTablePath()).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace icocal::testing {

inline constexpr const char* kAx3UsbPath = "/devices/pci0000:00/0000:00:14.0/usb1/1-2";

/// The umockdev-record description of the AX3 (umockdev_testbed_add_from_string).
inline std::string ax3Description() {
  const std::string usb = kAx3UsbPath;
  const std::string disk = usb + "/1-2:1.2/host6/target6:0:0/6:0:0:0/block/sdc";
  return "P: " + usb + "\n" +
         "E: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: ID_SERIAL_SHORT=CWA40123\n"
         "A: idVendor=04d8\nA: idProduct=0057\nA: serial=CWA40123\n"
         "A: manufacturer=Newcastle University\nA: product=AX3 Composite Device\n\n" +
         "P: " + usb + "/1-2:1.0\n" +
         "E: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nE: DRIVER=cdc_acm\n"
         "A: bInterfaceClass=02\nA: bInterfaceNumber=00\n\n" +
         "P: " + usb + "/1-2:1.0/tty/ttyACM0\n" +
         "N: ttyACM0\nE: DEVNAME=/dev/ttyACM0\nE: SUBSYSTEM=tty\n\n" + "P: " + usb + "/1-2:1.2\n" +
         "E: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nE: DRIVER=usb-storage\n"
         "A: bInterfaceClass=08\nA: bInterfaceNumber=02\n\n" +
         "P: " + disk + "\n" +
         "N: sdc=00\nE: DEVNAME=/dev/sdc\nE: SUBSYSTEM=block\nE: DEVTYPE=disk\n\n" + "P: " + disk +
         "/sdc1\n" +
         "N: sdc1=00\nE: DEVNAME=/dev/sdc1\nE: SUBSYSTEM=block\nE: DEVTYPE=partition\n"
         "A: partition=1\n\n";
}

/// A mount table (the /proc/self/mounts format) that mounts /dev/sdc1 at `mount_point`
/// (escaped as the kernel does: a space is \040).
inline void writeAx3MountTable(const std::string& table, const std::filesystem::path& mount_point) {
  std::string escaped;
  for (const char c : mount_point.string())
    escaped += c == ' ' ? std::string("\\040") : std::string(1, c);
  std::ofstream(table) << "proc /proc proc rw 0 0\n/dev/sdc1 " << escaped
                       << " vfat rw,nosuid,nodev 0 0\n";
}

}  // namespace icocal::testing
