#include "tracking/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/errors.h"

namespace scanpaint::tracking {

unsigned baud_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      throw InvalidInput("serial: unsupported baud rate " + std::to_string(baud) +
                         " (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)");
  }
}

SerialPort::SerialPort(const std::filesystem::path& path, int baud) {
  const speed_t speed = baud_constant(baud);
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw IoError(path, std::string("cannot open serial port: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    close();
    throw IoError(path, std::string("serial port is in use by another program: ") + std::strerror(error));
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int error = errno;
    close();
    throw IoError(path, std::string("not a serial port: ") + std::strerror(error));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // VMIN 1 with O_NONBLOCK: an empty read is EAGAIN, so a read of 0 bytes really means end of file.
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int error = errno;
    close();
    throw IoError(path, std::string("cannot configure serial port: ") + std::strerror(error));
  }
  ::tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() { close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void SerialPort::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

SerialPort::Result SerialPort::read_some(std::string& out, std::chrono::milliseconds timeout, int* errno_out) {
  if (errno_out) *errno_out = 0;
  if (fd_ < 0) return Result::closed;
  pollfd pfd{fd_, POLLIN, 0};
  const int ready = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
  if (ready < 0) {
    if (errno == EINTR) return Result::timeout;
    if (errno_out) *errno_out = errno;
    return Result::closed;
  }
  if (ready == 0) return Result::timeout;
  // Read what is there before believing a hang-up: the last records may precede it.
  char buffer[4096];
  bool got = false;
  while (true) {
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n > 0) {
      out.append(buffer, static_cast<std::size_t>(n));
      got = true;
      if (static_cast<std::size_t>(n) < sizeof buffer) break;
      continue;
    }
    if (n == 0) {
      if (got) return Result::ok;
      return Result::closed;  // EOF: the other end went away
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    if (got) return Result::ok;
    if (errno_out) *errno_out = errno;
    return Result::closed;  // EIO after a pty master closed, ENXIO/ENODEV after a USB unplug
  }
  if (got) return Result::ok;
  if (pfd.revents & (POLLHUP | POLLERR | POLLNVAL)) {
    if (errno_out) *errno_out = EIO;
    return Result::closed;
  }
  return Result::timeout;
}

SerialPort::Result SerialPort::write_all(std::string_view bytes, std::chrono::milliseconds timeout, int* errno_out) {
  if (errno_out) *errno_out = 0;
  if (fd_ < 0) return Result::closed;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n > 0) {
      bytes.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      if (errno_out) *errno_out = errno;
      return Result::closed;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return Result::timeout;
    pollfd pfd{fd_, POLLOUT, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(left.count()));
    if (ready > 0 && (pfd.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(pfd.revents & POLLOUT)) {
      if (errno_out) *errno_out = EIO;
      return Result::closed;
    }
  }
  return Result::ok;
}

void SerialPort::discard_input() noexcept {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace scanpaint::tracking
