#pragma once
// A raw serial line (termios): 8 data bits, no parity, 1 stop bit, no flow control, no line processing.
// Works the same on a real port, a USB serial adapter and a pseudo-terminal slave.

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>

namespace scanpaint::tracking {

//! Throws InvalidInput for a rate termios has no constant for.
unsigned baud_constant(int baud);

class SerialPort {
 public:
  enum class Result { ok, timeout, closed };

  SerialPort() = default;
  //! Opens (non-blocking, not the controlling terminal), takes an advisory lock so that two drivers do not
  //! share a port, and configures it. Throws IoError naming the path with the system's reason, or
  //! InvalidInput for an unsupported baud rate.
  SerialPort(const std::filesystem::path& path, int baud);
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  bool is_open() const { return fd_ >= 0; }
  void close() noexcept;

  //! Waits up to timeout for bytes and appends what is there to out. `closed` on EOF, EIO, a hang-up or any
  //! other error that means the device is gone; errno_out gets the reason then (0 for EOF).
  Result read_some(std::string& out, std::chrono::milliseconds timeout, int* errno_out = nullptr);
  //! Writes every byte, waiting for room up to timeout in total. `timeout` if the line would not take them.
  Result write_all(std::string_view bytes, std::chrono::milliseconds timeout, int* errno_out = nullptr);
  //! Drops bytes received but not read.
  void discard_input() noexcept;

 private:
  int fd_ = -1;
};

}  // namespace scanpaint::tracking
