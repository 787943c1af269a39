#pragma once

// Test support: a ROS 1 master of the test's own (Debian's `rosmaster
// --core`) on a free loopback port, so that test processes that ctest runs
// in parallel each have a graph of their own.
//
// Start() points this process at it: ROS_MASTER_URI=http://127.0.0.1:PORT/
// and ROS_IP=127.0.0.1 (the environment ros_io::Link::Connect reads), so the
// master must be started before the process connects its one node. The
// master's logs go to a temporary directory (ROS_LOG_DIR of the master
// only), removed with it.
//
// Keep the master until the process ends: the link is never destroyed and
// roscpp shuts the node down at exit, unregistering from the master; with
// the master gone first, that shutdown sometimes aborts the process
// (boost::lock_error from a spinner thread, about 1 exit in 3). Hold it in a
// function-local static made before the link connects (its destructor then
// runs after roscpp's exit handler), and end the node's publishers and
// subscriptions before (e.g. in a ::testing::Environment's TearDown).

#include <sys/types.h>

#include <memory>
#include <string>

#include "vilc/util/status.h"

namespace vilc::testing {

class RosMasterProcess {
 public:
  // A master that accepts connections, or the reason there is none (no
  // rosmaster, or none came up on any of a few free ports).
  static StatusOr<std::unique_ptr<RosMasterProcess>> Start();
  // Stops the master: SIGTERM, then waits for it.
  ~RosMasterProcess();
  RosMasterProcess(const RosMasterProcess&) = delete;
  RosMasterProcess& operator=(const RosMasterProcess&) = delete;

  std::string uri() const;  // http://127.0.0.1:PORT/
  int port() const { return port_; }

 private:
  RosMasterProcess(pid_t pid, int port, std::string log_dir)
      : pid_(pid), port_(port), log_dir_(std::move(log_dir)) {}

  pid_t pid_ = -1;
  int port_ = 0;
  std::string log_dir_;
};

}  // namespace vilc::testing
