// The Slurm backend: a plan becomes a folder with a manifest, a job-array script whose tasks
// each run one cell into their own shard database, a merge job and a submit script.
//
//   DIR/manifest        index → cell (plan.h)
//   DIR/array.sbatch    #SBATCH --array=0-(N-1)%P, logs DIR/logs/%A_%a.out, --signal=B:USR1@120,
//                       --requeue; runs `qwr task --manifest DIR/manifest --index $ID
//                       --db DIR/shards/$ID.sqlite`, forwarding USR1/TERM to it and requeueing
//                       the task when it exits 75 (interrupted, resumable)
//   DIR/merge.sbatch    `qwr db merge DIR/shards/*.sqlite --into DB`
//   DIR/submit.sh       sbatch --parsable the array, then the merge with --dependency=afterok;
//                       writes the job ids to DIR/jobs
#ifndef QWR_SWEEPS_SLURM_H_
#define QWR_SWEEPS_SLURM_H_

#include <string>

#include "sweeps/plan.h"

namespace qwr::sweeps {

// Resources and paths of the generated jobs.
struct SlurmOptions {
  std::string qwr_binary;         // absolute path of the qwr binary on the cluster's nodes
  std::string db;                 // the database the merge job writes into
  int max_parallel = 0;           // P in --array=0-(N-1)%P; 0: no limit
  std::string time = "24:00:00";  // --time of an array task
  int cpus_per_task = 1;
  std::string mem = "4G";
  std::string partition;  // empty: the cluster's default
  std::string merge_time = "01:00:00";
  std::string job_name;  // empty: "qwr-<sweep name>"
};

// Writes the manifest and the three scripts into `dir` (created, with logs/ and shards/);
// paths inside are absolute. Throws core::UsageError for an empty plan or paths that cannot be
// written into #SBATCH lines (whitespace, quotes, '%'), core::RuntimeError for I/O errors.
void WriteSlurm(const Plan& plan, const std::string& dir, const SlurmOptions& options);

}  // namespace qwr::sweeps

#endif  // QWR_SWEEPS_SLURM_H_
