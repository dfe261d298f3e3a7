#pragma once
// The MPI mode of `sensorcl run` (built with SENSORCL_MPI, Open MPI):
//
//   mpirun -np N sensorcl run SCENARIO.json --out DIR [--rank-timeout S]
//
// Every rank loads the scenario and opens its own devices (--devices N each).
// Rank 0 runs it as one process would: the dynamics, the lockstep sensors,
// the plan, delivery and every output file. The plan covers all ranks'
// devices (rank 0's first, then rank 1's, ...), with the cost model of one
// process, so sensor groups spread over ranks as they spread over devices.
// A frame planned on another rank's device travels as a render request
// (engine/remote_render.hpp): its scene snapshots first, each sent once to
// each rank that needs it (the state packet), then the request; the rank
// renders it on a DeviceWorker and returns the frame, which rank 0 delivers
// in its place. Outputs are byte-identical to a run without MPI.
//
// Why rank 0 writes everything: one writer keeps the manifest, the CSVs and
// the MCAP in delivery order with no merge step, and a failed run still
// leaves what was delivered. The other way, ranks writing their own files
// and a merge at the end, would save sending point clouds back; it needs a
// merge that reorders MCAP chunks, kept in mind for many-node runs.
//
// Faults: each side sends a heartbeat every second and expects a message
// from the other at least every --rank-timeout seconds (default 30). A rank
// that dies (mpirun then ends the job, naming the rank) or hangs fails the
// run with an Error naming the rank; frames delivered before stay written,
// and the job is aborted rather than left waiting.
#include <cstdint>
#include <memory>
#include <string>

#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"

namespace sensorcl::mpi {


struct Traffic {
  int ranks = 1;
  uint64_t scene_updates = 0, snapshot_bytes = 0;  // state packets sent (one per rank and moment)
  uint64_t requests = 0, request_bytes = 0;
  uint64_t frames = 0, frame_bytes = 0;  // outputs received
  std::string describe() const;
};

// MPI from MPI_Init_thread to MPI_Finalize, for the whole `run`.
class Session {
public:
  Session();
  ~Session();  // MPI_Finalize
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  // Ends every rank now (MPI_Abort): after a failure that others may wait on.
  [[noreturn]] void abort(int code);

private:
  int rank_ = 0, size_ = 1;
};

// Rank 0: the other ranks' devices, and the thread that talks to them.
class Ranks;
std::shared_ptr<Ranks> connect_ranks(Session& session, const Scenario& scenario, double timeout_s);
std::shared_ptr<RemoteDevices> remote_devices(const std::shared_ptr<Ranks>& ranks);
// After the run: tells every rank to stop and waits for them; the traffic.
Traffic stop_ranks(Ranks& ranks);

// Ranks > 0: render what rank 0 asks until it says stop. Error on failure.
void serve(Session& session, Scenario& scenario, const ScenarioRunOptions& options, double timeout_s);

}  // namespace sensorcl::mpi
