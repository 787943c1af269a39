#include "vilc/drivers/ur_rtde.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include <fmt/format.h>

namespace vilc {
namespace {

using RtdeClock = std::chrono::steady_clock;

RtdeClock::time_point RtdeDeadlineAfter(double timeout_s) {
  return RtdeClock::now() + std::chrono::duration_cast<RtdeClock::duration>(
                                std::chrono::duration<double>(std::max(timeout_s, 0.0)));
}

// Milliseconds left until `deadline` (0 when past), for poll().
int RtdeMillisecondsLeft(RtdeClock::time_point deadline) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - RtdeClock::now()).count();
  return static_cast<int>(std::clamp<int64_t>(left, 0, 1 << 30));
}

// Waits until `fd` is readable (POLLIN) or writable (POLLOUT) before `deadline`.
Status RtdeWaitFor(int fd, short events, RtdeClock::time_point deadline, double timeout_s) {
  while (true) {
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, RtdeMillisecondsLeft(deadline));
    if (n > 0) {
      return Status::Ok();
    }
    if (n == 0) {
      return IoError("timeout after {} s", timeout_s);
    }
    if (errno != EINTR) {
      return IoError("poll: {}", std::strerror(errno));
    }
  }
}

constexpr size_t kRtdeHeaderSize = 3;  // uint16 size + uint8 type

}  // namespace

// ---------------------------------------------------------------- sockets

UrTcpSocket::~UrTcpSocket() { Close(); }

UrTcpSocket::UrTcpSocket(UrTcpSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UrTcpSocket& UrTcpSocket::operator=(UrTcpSocket&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

void UrTcpSocket::Close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void UrTcpSocket::Shutdown() const {
  if (fd_ >= 0) {
    ::shutdown(fd_, SHUT_RDWR);
  }
}

StatusOr<UrTcpSocket> UrTcpSocket::Connect(const std::string& host, int port, double timeout_s) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int e = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); e != 0) {
    return IoError("{}:{}: cannot resolve the host: {}", host, port, ::gai_strerror(e));
  }
  UrTcpSocket socket(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!socket.is_open()) {
    ::freeaddrinfo(found);
    return IoError("{}:{}: socket: {}", host, port, std::strerror(errno));
  }
  const int rc = ::connect(socket.fd(), found->ai_addr, found->ai_addrlen);
  ::freeaddrinfo(found);
  if (rc != 0 && errno != EINPROGRESS) {
    return IoError("{}:{}: connect: {}", host, port, std::strerror(errno));
  }
  if (rc != 0) {
    if (Status s = RtdeWaitFor(socket.fd(), POLLOUT, RtdeDeadlineAfter(timeout_s), timeout_s);
        !s.ok()) {
      return IoError("{}:{}: connect: {}", host, port, s.message());
    }
    int error = 0;
    socklen_t size = sizeof(error);
    ::getsockopt(socket.fd(), SOL_SOCKET, SO_ERROR, &error, &size);
    if (error != 0) {
      return IoError("{}:{}: connect: {}", host, port, std::strerror(error));
    }
  }
  const int one = 1;
  ::setsockopt(socket.fd(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return socket;
}

Status UrTcpSocket::WriteAll(std::string_view data, double timeout_s) const {
  const RtdeClock::time_point deadline = RtdeDeadlineAfter(timeout_s);
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n =
        ::send(fd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
      if (Status s = RtdeWaitFor(fd_, POLLOUT, deadline, timeout_s); !s.ok()) {
        return IoError("send: {}", s.message());
      }
      continue;
    }
    return IoError("send: {}", n < 0 ? std::strerror(errno) : "connection closed");
  }
  return Status::Ok();
}

StatusOr<std::string> UrTcpSocket::ReadExact(size_t size, double timeout_s) const {
  const RtdeClock::time_point deadline = RtdeDeadlineAfter(timeout_s);
  std::string out(size, '\0');
  size_t got = 0;
  while (got < size) {
    const ssize_t n = ::recv(fd_, out.data() + got, size - got, MSG_DONTWAIT);
    if (n > 0) {
      got += static_cast<size_t>(n);
      continue;
    }
    if (n == 0) {
      return IoError("connection closed");
    }
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
      if (Status s = RtdeWaitFor(fd_, POLLIN, deadline, timeout_s); !s.ok()) {
        return s;
      }
      continue;
    }
    return IoError("recv: {}", std::strerror(errno));
  }
  return out;
}

StatusOr<std::string> UrTcpSocket::ReadLine(double timeout_s, size_t max_size) const {
  const RtdeClock::time_point deadline = RtdeDeadlineAfter(timeout_s);
  std::string line;
  while (line.size() < max_size) {
    // One byte at a time: dashboard answers are short and the stream must
    // not be read past the line.
    StatusOr<std::string> c =
        ReadExact(1, std::chrono::duration<double>(deadline - RtdeClock::now()).count());
    if (!c.ok()) {
      return c.status();
    }
    if ((*c)[0] == '\n') {
      if (!line.empty() && line.back() == '\r') {
        line.pop_back();
      }
      return line;
    }
    line += (*c)[0];
  }
  return IoError("line longer than {} bytes", max_size);
}

// ---------------------------------------------------------------- RTDE packages

RtdeWriter& RtdeWriter::U8(uint8_t value) {
  data_ += static_cast<char>(value);
  return *this;
}
RtdeWriter& RtdeWriter::U16(uint16_t value) {
  return U8(static_cast<uint8_t>(value >> 8)).U8(static_cast<uint8_t>(value));
}
RtdeWriter& RtdeWriter::U32(uint32_t value) {
  return U16(static_cast<uint16_t>(value >> 16)).U16(static_cast<uint16_t>(value));
}
RtdeWriter& RtdeWriter::U64(uint64_t value) {
  return U32(static_cast<uint32_t>(value >> 32)).U32(static_cast<uint32_t>(value));
}
RtdeWriter& RtdeWriter::I32(int32_t value) { return U32(static_cast<uint32_t>(value)); }
// IEEE 754 binary64, big-endian: the bits of the double as a uint64.
RtdeWriter& RtdeWriter::F64(double value) { return U64(std::bit_cast<uint64_t>(value)); }
RtdeWriter& RtdeWriter::Bytes(std::string_view bytes) {
  data_ += bytes;
  return *this;
}

bool RtdeReader::Take(size_t size) {
  if (!ok_ || remaining() < size) {
    ok_ = false;
    return false;
  }
  return true;
}
uint8_t RtdeReader::U8() {
  if (!Take(1)) {
    return 0;
  }
  return static_cast<uint8_t>(data_[pos_++]);
}
uint16_t RtdeReader::U16() {
  const uint16_t high = U8();
  return static_cast<uint16_t>((high << 8) | U8());
}
uint32_t RtdeReader::U32() {
  const uint32_t high = U16();
  return (high << 16) | U16();
}
uint64_t RtdeReader::U64() {
  const uint64_t high = U32();
  return (high << 32) | U32();
}
int32_t RtdeReader::I32() { return static_cast<int32_t>(U32()); }
double RtdeReader::F64() { return std::bit_cast<double>(U64()); }
std::string RtdeReader::Bytes(size_t size) {
  if (!Take(size)) {
    return {};
  }
  std::string out(data_.substr(pos_, size));
  pos_ += size;
  return out;
}
std::string RtdeReader::Rest() { return Bytes(remaining()); }

std::string EncodeRtdePackage(RtdePackageType type, std::string_view payload) {
  VILC_CHECK(payload.size() + kRtdeHeaderSize <= 0xFFFF, "RTDE payload of {} bytes",
             payload.size());
  RtdeWriter w;
  w.U16(static_cast<uint16_t>(payload.size() + kRtdeHeaderSize))
      .U8(static_cast<uint8_t>(type))
      .Bytes(payload);
  return w.data();
}

StatusOr<RtdePackage> ReadRtdePackage(const UrTcpSocket& socket, double timeout_s) {
  const RtdeClock::time_point deadline = RtdeDeadlineAfter(timeout_s);
  StatusOr<std::string> header = socket.ReadExact(kRtdeHeaderSize, timeout_s);
  if (!header.ok()) {
    return header.status();
  }
  RtdeReader r(*header);
  const uint16_t size = r.U16();
  RtdePackage package;
  package.type = r.U8();
  if (size < kRtdeHeaderSize) {
    return ParseError("RTDE package of size {} (less than its header)", size);
  }
  StatusOr<std::string> payload = socket.ReadExact(
      size - kRtdeHeaderSize,
      std::max(0.0, std::chrono::duration<double>(deadline - RtdeClock::now()).count()));
  if (!payload.ok()) {
    return payload.status();
  }
  package.payload = std::move(payload).value();
  return package;
}

// ---------------------------------------------------------------- RTDE variables

namespace {

constexpr struct {
  RtdeVariableType type;
  const char* name;
} kRtdeTypeNames[] = {
    {RtdeVariableType::kDouble, "DOUBLE"}, {RtdeVariableType::kVector6d, "VECTOR6D"},
    {RtdeVariableType::kUint64, "UINT64"}, {RtdeVariableType::kUint32, "UINT32"},
    {RtdeVariableType::kInt32, "INT32"},   {RtdeVariableType::kUint8, "UINT8"},
    {RtdeVariableType::kBool, "BOOL"},
};

}  // namespace

const char* RtdeVariableTypeName(RtdeVariableType type) {
  for (const auto& entry : kRtdeTypeNames) {
    if (entry.type == type) {
      return entry.name;
    }
  }
  return "UNKNOWN";
}

StatusOr<RtdeVariableType> ParseRtdeVariableType(std::string_view name) {
  for (const auto& entry : kRtdeTypeNames) {
    if (name == entry.name) {
      return entry.type;
    }
  }
  return ParseError("RTDE variable type '{}' is not one the driver reads", name);
}

std::string EncodeRtdeData(int protocol, uint8_t recipe_id, const std::vector<RtdeValue>& values) {
  RtdeWriter w;
  if (protocol >= 2) {
    w.U8(recipe_id);
  }
  for (const RtdeValue& v : values) {
    switch (v.type) {
      case RtdeVariableType::kDouble:
        w.F64(v.number);
        break;
      case RtdeVariableType::kVector6d:
        for (double x : v.vector6d) {
          w.F64(x);
        }
        break;
      case RtdeVariableType::kUint64:
        w.U64(v.unsigned_integer);
        break;
      case RtdeVariableType::kUint32:
        w.U32(static_cast<uint32_t>(v.unsigned_integer));
        break;
      case RtdeVariableType::kInt32:
        w.I32(v.signed_integer);
        break;
      case RtdeVariableType::kUint8:
      case RtdeVariableType::kBool:
        w.U8(static_cast<uint8_t>(v.unsigned_integer));
        break;
    }
  }
  return w.data();
}

StatusOr<std::vector<RtdeValue>> DecodeRtdeData(std::string_view payload, int protocol,
                                                const std::vector<RtdeVariableType>& types,
                                                uint8_t* recipe_id) {
  RtdeReader r(payload);
  const uint8_t id = protocol >= 2 ? r.U8() : 0;
  if (recipe_id != nullptr) {
    *recipe_id = id;
  }
  std::vector<RtdeValue> values(types.size());
  for (size_t i = 0; i < types.size(); ++i) {
    RtdeValue& v = values[i];
    v.type = types[i];
    switch (v.type) {
      case RtdeVariableType::kDouble:
        v.number = r.F64();
        break;
      case RtdeVariableType::kVector6d:
        for (double& x : v.vector6d) {
          x = r.F64();
        }
        break;
      case RtdeVariableType::kUint64:
        v.unsigned_integer = r.U64();
        break;
      case RtdeVariableType::kUint32:
        v.unsigned_integer = r.U32();
        break;
      case RtdeVariableType::kInt32:
        v.signed_integer = r.I32();
        break;
      case RtdeVariableType::kUint8:
      case RtdeVariableType::kBool:
        v.unsigned_integer = r.U8();
        break;
    }
  }
  if (!r.ok() || r.remaining() != 0) {
    return ParseError("RTDE data package of {} bytes does not match the recipe ({} variables)",
                      payload.size(), types.size());
  }
  return values;
}

std::string EncodeRtdeTextMessage(int protocol, const RtdeTextMessage& message) {
  RtdeWriter w;
  if (protocol >= 2) {
    const std::string text = message.message.substr(0, 255);
    const std::string source = message.source.substr(0, 255);
    w.U8(static_cast<uint8_t>(text.size())).Bytes(text);
    w.U8(static_cast<uint8_t>(source.size())).Bytes(source);
    w.U8(static_cast<uint8_t>(message.level));
  } else {
    w.U8(static_cast<uint8_t>(message.level)).Bytes(message.message);
  }
  return w.data();
}

StatusOr<RtdeTextMessage> DecodeRtdeTextMessage(std::string_view payload, int protocol) {
  RtdeReader r(payload);
  RtdeTextMessage m;
  if (protocol >= 2) {
    m.message = r.Bytes(r.U8());
    m.source = r.Bytes(r.U8());
    m.level = r.U8();
  } else {
    m.level = r.U8();
    m.message = r.Rest();
  }
  if (!r.ok()) {
    return ParseError("RTDE text message of {} bytes is truncated", payload.size());
  }
  return m;
}

std::vector<std::string> SplitRtdeNames(std::string_view text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    out.emplace_back(text.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) {
      return out;
    }
    start = comma + 1;
  }
}

// ---------------------------------------------------------------- RTDE client

std::string UrControlVersion::ToString() const {
  return fmt::format("{}.{}.{}.{}", major, minor, bugfix, build);
}

StatusOr<RtdeClient> RtdeClient::Connect(const std::string& host, int port, double timeout_s) {
  StatusOr<UrTcpSocket> socket = UrTcpSocket::Connect(host, port, timeout_s);
  if (!socket.ok()) {
    return socket.status();
  }
  return RtdeClient(std::move(socket).value(), timeout_s);
}

Status RtdeClient::Send(RtdePackageType type, std::string_view payload) {
  return socket_.WriteAll(EncodeRtdePackage(type, payload), timeout_s_);
}

StatusOr<RtdePackage> RtdeClient::Await(RtdePackageType type, double timeout_s) {
  const RtdeClock::time_point deadline = RtdeDeadlineAfter(timeout_s);
  while (true) {
    const double left = std::chrono::duration<double>(deadline - RtdeClock::now()).count();
    StatusOr<RtdePackage> package = ReadRtdePackage(socket_, std::max(left, 0.0));
    if (!package.ok()) {
      return package.status();
    }
    if (package->type == static_cast<uint8_t>(type)) {
      return package;
    }
    if (package->type == static_cast<uint8_t>(RtdePackageType::kTextMessage)) {
      StatusOr<RtdeTextMessage> m = DecodeRtdeTextMessage(package->payload, protocol_);
      if (m.ok()) {
        messages_.push_back(std::move(m).value());
      }
    }
    // Anything else (data packages still in flight after a pause) is dropped.
  }
}

StatusOr<RtdePackage> RtdeClient::Request(RtdePackageType type, std::string_view payload) {
  if (Status s = Send(type, payload); !s.ok()) {
    return s;
  }
  return Await(type, timeout_s_);
}

Status RtdeClient::NegotiateProtocol() {
  for (const uint16_t version : {uint16_t{2}, uint16_t{1}}) {
    StatusOr<RtdePackage> answer =
        Request(RtdePackageType::kRequestProtocolVersion, RtdeWriter().U16(version).data());
    if (!answer.ok()) {
      return Status(answer.status().code(),
                    fmt::format("RTDE protocol version request: {}", answer.status().message()));
    }
    RtdeReader r(answer->payload);
    if (r.U8() == 1 && r.ok()) {
      protocol_ = version;
      return Status::Ok();
    }
  }
  return FailedPrecondition("the controller refused RTDE protocol versions 2 and 1");
}

StatusOr<UrControlVersion> RtdeClient::GetControllerVersion() {
  StatusOr<RtdePackage> answer = Request(RtdePackageType::kGetUrControlVersion, "");
  if (!answer.ok()) {
    return answer.status();
  }
  RtdeReader r(answer->payload);
  UrControlVersion v{r.U32(), r.U32(), r.U32(), r.U32()};
  if (!r.ok()) {
    return ParseError("RTDE controller version answer of {} bytes", answer->payload.size());
  }
  return v;
}

Status RtdeClient::SetupOutputs(double frequency, const std::vector<std::string>& names) {
  std::string joined;
  for (const std::string& name : names) {
    if (!joined.empty()) {
      joined += ',';
    }
    joined += name;
  }
  RtdeWriter w;
  if (protocol_ >= 2) {
    w.F64(frequency);
  }
  w.Bytes(joined);
  StatusOr<RtdePackage> answer = Request(RtdePackageType::kSetupOutputs, w.data());
  if (!answer.ok()) {
    return answer.status();
  }
  RtdeReader r(answer->payload);
  recipe_id_ = protocol_ >= 2 ? r.U8() : 0;
  const std::vector<std::string> type_names = SplitRtdeNames(r.Rest());
  if (!r.ok() || type_names.size() != names.size()) {
    return ParseError("RTDE output setup: {} types for {} variables", type_names.size(),
                      names.size());
  }
  types_.clear();
  for (size_t i = 0; i < names.size(); ++i) {
    if (type_names[i] == "NOT_FOUND") {
      return NotFound("RTDE output setup: the controller has no variable '{}' (NOT_FOUND)",
                      names[i]);
    }
    StatusOr<RtdeVariableType> type = ParseRtdeVariableType(type_names[i]);
    if (!type.ok()) {
      return Status(type.status().code(),
                    fmt::format("RTDE output '{}': {}", names[i], type.status().message()));
    }
    types_.push_back(*type);
  }
  names_ = names;
  return Status::Ok();
}

Status RtdeClient::Start() {
  StatusOr<RtdePackage> answer = Request(RtdePackageType::kStart, "");
  if (!answer.ok()) {
    return answer.status();
  }
  if (RtdeReader(answer->payload).U8() != 1) {
    return FailedPrecondition("the controller refused to start the RTDE output stream");
  }
  return Status::Ok();
}

Status RtdeClient::Pause() {
  StatusOr<RtdePackage> answer = Request(RtdePackageType::kPause, "");
  if (!answer.ok()) {
    return answer.status();
  }
  if (RtdeReader(answer->payload).U8() != 1) {
    return FailedPrecondition("the controller refused to pause the RTDE output stream");
  }
  return Status::Ok();
}

StatusOr<std::vector<RtdeValue>> RtdeClient::Receive(double timeout_s) {
  StatusOr<RtdePackage> package = Await(RtdePackageType::kDataPackage, timeout_s);
  if (!package.ok()) {
    return package.status();
  }
  uint8_t id = 0;
  StatusOr<std::vector<RtdeValue>> values =
      DecodeRtdeData(package->payload, protocol_, types_, &id);
  if (values.ok() && protocol_ >= 2 && id != recipe_id_) {
    return ParseError("RTDE data package of recipe {}, expected {}", id, recipe_id_);
  }
  return values;
}

std::vector<RtdeTextMessage> RtdeClient::TakeMessages() { return std::exchange(messages_, {}); }

// ---------------------------------------------------------------- script and dashboard

Status SendUrScript(const std::string& host, int port, const std::string& script,
                    double timeout_s) {
  StatusOr<UrTcpSocket> socket = UrTcpSocket::Connect(host, port, timeout_s);
  if (!socket.ok()) {
    return socket.status();
  }
  if (Status s = socket->WriteAll(script, timeout_s); !s.ok()) {
    return IoError("{}:{}: sending the script: {}", host, port, s.message());
  }
  // Closing our side tells the controller the text is complete.
  ::shutdown(socket->fd(), SHUT_WR);
  return Status::Ok();
}

StatusOr<UrDashboardClient> UrDashboardClient::Connect(const std::string& host, int port,
                                                       double timeout_s) {
  StatusOr<UrTcpSocket> socket = UrTcpSocket::Connect(host, port, timeout_s);
  if (!socket.ok()) {
    return socket.status();
  }
  StatusOr<std::string> greeting = socket->ReadLine(timeout_s);
  if (!greeting.ok()) {
    return IoError("dashboard {}:{}: no greeting: {}", host, port, greeting.status().message());
  }
  if (greeting->rfind("Connected: Universal Robots Dashboard Server", 0) != 0) {
    return ParseError("dashboard {}:{}: unexpected greeting '{}'", host, port, *greeting);
  }
  return UrDashboardClient(std::move(socket).value(), timeout_s);
}

StatusOr<std::string> UrDashboardClient::Command(const std::string& command) {
  if (Status s = socket_.WriteAll(command + "\n", timeout_s_); !s.ok()) {
    return IoError("dashboard '{}': {}", command, s.message());
  }
  StatusOr<std::string> answer = socket_.ReadLine(timeout_s_);
  if (!answer.ok()) {
    return IoError("dashboard '{}': {}", command, answer.status().message());
  }
  return answer;
}

StatusOr<std::string> UrDashboardClient::Field(const std::string& command,
                                               const std::string& prefix) {
  StatusOr<std::string> answer = Command(command);
  if (!answer.ok()) {
    return answer;
  }
  if (answer->rfind(prefix, 0) != 0) {
    return ParseError("dashboard '{}': unexpected answer '{}'", command, *answer);
  }
  return answer->substr(prefix.size());
}

StatusOr<std::string> UrDashboardClient::RobotMode() { return Field("robotmode", "Robotmode: "); }

StatusOr<std::string> UrDashboardClient::SafetyStatus() {
  return Field("safetystatus", "Safetystatus: ");
}

StatusOr<std::string> UrDashboardClient::ProgramState() { return Command("programState"); }

Status UrDashboardClient::StopProgram() {
  StatusOr<std::string> answer = Command("stop");
  if (!answer.ok()) {
    return answer.status();
  }
  if (*answer != "Stopped") {
    return FailedPrecondition("dashboard 'stop': {}", *answer);
  }
  return Status::Ok();
}

Status UrDashboardClient::UnlockProtectiveStop() {
  StatusOr<std::string> popup = Command("close safety popup");
  if (!popup.ok()) {
    return popup.status();
  }
  StatusOr<std::string> answer = Command("unlock protective stop");
  if (!answer.ok()) {
    return answer.status();
  }
  if (*answer != "Protective stop releasing") {
    return FailedPrecondition("dashboard 'unlock protective stop': {}", *answer);
  }
  return Status::Ok();
}

// ---------------------------------------------------------------- mode names

namespace {

std::string UrNameIn(const char* const* names, int count, int value, int first, const char* what) {
  const int index = value - first;
  if (index < 0 || index >= count) {
    return fmt::format("{} {}", what, value);
  }
  return names[index];
}

}  // namespace

std::string UrRobotModeName(int mode) {
  static constexpr const char* kNames[] = {
      "NO_CONTROLLER", "DISCONNECTED", "CONFIRM_SAFETY", "BOOTING", "POWER_OFF",
      "POWER_ON",      "IDLE",         "BACKDRIVE",      "RUNNING", "UPDATING_FIRMWARE"};
  return UrNameIn(kNames, 10, mode, -1, "robot mode");
}

std::string UrSafetyModeName(int mode) {
  static constexpr const char* kNames[] = {"NORMAL",
                                           "REDUCED",
                                           "PROTECTIVE_STOP",
                                           "RECOVERY",
                                           "SAFEGUARD_STOP",
                                           "SYSTEM_EMERGENCY_STOP",
                                           "ROBOT_EMERGENCY_STOP",
                                           "VIOLATION",
                                           "FAULT",
                                           "VALIDATE_JOINT_ID",
                                           "UNDEFINED_SAFETY_MODE",
                                           "AUTOMATIC_MODE_SAFEGUARD_STOP",
                                           "SYSTEM_THREE_POSITION_ENABLING_STOP"};
  return UrNameIn(kNames, 13, mode, 1, "safety mode");
}

std::string UrRuntimeStateName(int state) {
  static constexpr const char* kNames[] = {"STOPPING", "STOPPED", "PLAYING",
                                           "PAUSING",  "PAUSED",  "RESUMING"};
  return UrNameIn(kNames, 6, state, 0, "runtime state");
}

}  // namespace vilc
