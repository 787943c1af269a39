#pragma once

// The three network interfaces of a Universal Robots controller (CB3 and
// e-Series) that the UR driver uses, over plain POSIX TCP sockets (there is
// no Debian package of a UR client library):
//
//  - RTDE (port 30004), the Real-Time Data Exchange: binary packages
//      uint16 size (big-endian, header included) | uint8 type | payload
//    with the types below. The client negotiates the protocol version
//    ('V', v2, v1 if refused), asks the controller version ('v'), sets up
//    an output recipe ('O': v2 sends the frequency as a double before the
//    comma-separated variable names; the answer is a recipe id (v2) and the
//    variable types, "NOT_FOUND" for an unknown name), starts ('S') and
//    pauses ('P') the stream of data packages ('U': the recipe id (v2) and
//    the values, big-endian, in the recipe's order). The controller may send
//    text messages ('M') in between.
//  - the secondary interface (port 30002): URScript text sent as-is; a
//    `def ... end` program received there runs at once.
//  - the dashboard server (port 29999): one command a line, one answer a
//    line, after the greeting "Connected: Universal Robots Dashboard Server".
//
// None of these interfaces has credentials: whoever reaches the ports
// controls the robot, so they belong on a cell network.
//
// Every call takes a timeout; nothing blocks forever.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

// ---------------------------------------------------------------- sockets

// A connected TCP socket (closed by the destructor).
class UrTcpSocket {
 public:
  UrTcpSocket() = default;
  explicit UrTcpSocket(int fd) : fd_(fd) {}
  ~UrTcpSocket();
  UrTcpSocket(UrTcpSocket&& other) noexcept;
  UrTcpSocket& operator=(UrTcpSocket&& other) noexcept;
  UrTcpSocket(const UrTcpSocket&) = delete;
  UrTcpSocket& operator=(const UrTcpSocket&) = delete;

  // Connects to host:port (an IPv4 address or a name) within `timeout_s`.
  static StatusOr<UrTcpSocket> Connect(const std::string& host, int port, double timeout_s);

  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  // Writes all of `data` within `timeout_s`.
  Status WriteAll(std::string_view data, double timeout_s) const;
  // Reads exactly `size` bytes within `timeout_s` (an error when the peer
  // closes first: "connection closed").
  StatusOr<std::string> ReadExact(size_t size, double timeout_s) const;
  // Reads up to and without the next '\n' (a '\r' before it is dropped).
  StatusOr<std::string> ReadLine(double timeout_s, size_t max_size = 4096) const;
  // Shuts the connection down (both directions) without closing the
  // descriptor: a thread blocked in a read returns.
  void Shutdown() const;
  void Close();

 private:
  int fd_ = -1;
};

// ---------------------------------------------------------------- RTDE packages

enum class RtdePackageType : uint8_t {
  kRequestProtocolVersion = 'V',
  kGetUrControlVersion = 'v',
  kTextMessage = 'M',
  kDataPackage = 'U',
  kSetupOutputs = 'O',
  kSetupInputs = 'I',
  kStart = 'S',
  kPause = 'P',
};

struct RtdePackage {
  uint8_t type = 0;
  std::string payload;
};

// Big-endian encoding of the RTDE payload fields.
class RtdeWriter {
 public:
  RtdeWriter& U8(uint8_t value);
  RtdeWriter& U16(uint16_t value);
  RtdeWriter& U32(uint32_t value);
  RtdeWriter& U64(uint64_t value);
  RtdeWriter& I32(int32_t value);
  RtdeWriter& F64(double value);
  RtdeWriter& Bytes(std::string_view bytes);
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

// Big-endian decoding; a read past the end sets !ok() and returns 0.
class RtdeReader {
 public:
  explicit RtdeReader(std::string_view data) : data_(data) {}
  uint8_t U8();
  uint16_t U16();
  uint32_t U32();
  uint64_t U64();
  int32_t I32();
  double F64();
  std::string Bytes(size_t size);
  std::string Rest();
  bool ok() const { return ok_; }
  size_t remaining() const { return data_.size() - pos_; }

 private:
  bool Take(size_t size);
  std::string_view data_;
  size_t pos_ = 0;
  bool ok_ = true;
};

// size (3 + payload) | type | payload. The payload must fit a uint16 size.
std::string EncodeRtdePackage(RtdePackageType type, std::string_view payload);
// Reads one package from `socket` within `timeout_s`.
StatusOr<RtdePackage> ReadRtdePackage(const UrTcpSocket& socket, double timeout_s);

// ---------------------------------------------------------------- RTDE variables

// The RTDE variable types the driver's recipe uses (the RTDE guide's names).
enum class RtdeVariableType { kDouble, kVector6d, kUint64, kUint32, kInt32, kUint8, kBool };
const char* RtdeVariableTypeName(RtdeVariableType type);  // "DOUBLE", "VECTOR6D", ...
StatusOr<RtdeVariableType> ParseRtdeVariableType(std::string_view name);

// One value of a data package; `type` says which member holds it.
struct RtdeValue {
  RtdeVariableType type = RtdeVariableType::kDouble;
  double number = 0.0;               // DOUBLE
  std::array<double, 6> vector6d{};  // VECTOR6D
  uint64_t unsigned_integer = 0;     // UINT64, UINT32, UINT8, BOOL
  int32_t signed_integer = 0;        // INT32
};

// The data package payload: the recipe id (protocol v2 only) and the values.
std::string EncodeRtdeData(int protocol, uint8_t recipe_id, const std::vector<RtdeValue>& values);
// Decodes a data package payload of a recipe with `types`: the whole payload
// must be used.
StatusOr<std::vector<RtdeValue>> DecodeRtdeData(std::string_view payload, int protocol,
                                                const std::vector<RtdeVariableType>& types,
                                                uint8_t* recipe_id = nullptr);

// A text message from the controller (v2: message, source, level; v1: level
// and message). Levels: 0 exception, 1 error, 2 warning, 3 info.
struct RtdeTextMessage {
  std::string message;
  std::string source;
  int level = 3;
};
std::string EncodeRtdeTextMessage(int protocol, const RtdeTextMessage& message);
StatusOr<RtdeTextMessage> DecodeRtdeTextMessage(std::string_view payload, int protocol);

// Splits "a,b,c" at the commas (no trimming).
std::vector<std::string> SplitRtdeNames(std::string_view text);

// ---------------------------------------------------------------- RTDE client

struct UrControlVersion {
  uint32_t major = 0;
  uint32_t minor = 0;
  uint32_t bugfix = 0;
  uint32_t build = 0;
  // 3 = CB3 (RTDE up to 125 Hz), 5 = e-Series (up to 500 Hz).
  bool e_series() const { return major >= 5; }
  std::string ToString() const;
};

class RtdeClient {
 public:
  // Connects to the RTDE port; `timeout_s` bounds every later call too.
  static StatusOr<RtdeClient> Connect(const std::string& host, int port, double timeout_s);

  // Asks for protocol 2, then 1 if the controller refuses 2.
  Status NegotiateProtocol();
  int protocol() const { return protocol_; }
  StatusOr<UrControlVersion> GetControllerVersion();
  // Sets up the output recipe (the frequency is sent with protocol 2 only);
  // an unknown variable is an error naming it.
  Status SetupOutputs(double frequency, const std::vector<std::string>& names);
  const std::vector<RtdeVariableType>& output_types() const { return types_; }
  Status Start();
  // Pauses the stream (data packages still in flight are dropped).
  Status Pause();
  // The next data package within `timeout_s`; text messages met on the way
  // are kept for TakeMessages().
  StatusOr<std::vector<RtdeValue>> Receive(double timeout_s);
  std::vector<RtdeTextMessage> TakeMessages();
  // Sends a package as-is (tests).
  Status Send(RtdePackageType type, std::string_view payload);
  void Close() { socket_.Close(); }

 private:
  RtdeClient(UrTcpSocket socket, double timeout_s)
      : socket_(std::move(socket)), timeout_s_(timeout_s) {}
  // The answer of type `type` to a request (text messages kept, data packages
  // skipped).
  StatusOr<RtdePackage> Request(RtdePackageType type, std::string_view payload);
  StatusOr<RtdePackage> Await(RtdePackageType type, double timeout_s);

  UrTcpSocket socket_;
  double timeout_s_ = 1.0;
  int protocol_ = 1;
  uint8_t recipe_id_ = 0;
  std::vector<std::string> names_;
  std::vector<RtdeVariableType> types_;
  std::vector<RtdeTextMessage> messages_;
};

// ---------------------------------------------------------------- script and dashboard

// Sends a URScript program to the secondary (or primary) interface and
// closes the connection.
Status SendUrScript(const std::string& host, int port, const std::string& script, double timeout_s);

// The dashboard server: robot mode, safety status, program state, stopping a
// program and (as an operator's explicit action only) unlocking a
// protective stop.
class UrDashboardClient {
 public:
  // Connects and reads the greeting.
  static StatusOr<UrDashboardClient> Connect(const std::string& host, int port, double timeout_s);
  // Sends one command line and returns the answer line.
  StatusOr<std::string> Command(const std::string& command);
  // "Robotmode: RUNNING" -> "RUNNING", "Safetystatus: NORMAL" -> "NORMAL".
  StatusOr<std::string> RobotMode();
  StatusOr<std::string> SafetyStatus();
  // "STOPPED vilc_run_3" as the controller answers.
  StatusOr<std::string> ProgramState();
  // Stops the running program ("Stopped").
  Status StopProgram();
  // The operator's actions after a protective stop, never done by the
  // driver on its own: `close safety popup`, `unlock protective stop`.
  Status UnlockProtectiveStop();

 private:
  UrDashboardClient(UrTcpSocket socket, double timeout_s)
      : socket_(std::move(socket)), timeout_s_(timeout_s) {}
  StatusOr<std::string> Field(const std::string& command, const std::string& prefix);

  UrTcpSocket socket_;
  double timeout_s_ = 1.0;
};

// The names of the robot_mode, safety_mode and runtime_state values
// (RUNNING, PROTECTIVE_STOP, PLAYING, ...), "mode N" for an unknown one.
std::string UrRobotModeName(int mode);
std::string UrSafetyModeName(int mode);
std::string UrRuntimeStateName(int state);

// The values the driver checks.
inline constexpr int kUrRobotModeRunning = 7;
inline constexpr int kUrSafetyModeNormal = 1;
inline constexpr int kUrSafetyModeReduced = 2;
inline constexpr int kUrSafetyModeProtectiveStop = 3;
inline constexpr uint32_t kUrRuntimeStopped = 1;
inline constexpr uint32_t kUrRuntimePlaying = 2;
inline constexpr uint32_t kUrRuntimePaused = 4;

}  // namespace vilc
