#!/usr/bin/env bash
# An example Slurm batch script for a fit over MPI ranks (README: "Running on
# a cluster"); not run in CI. Adapt the resources, the module lines and the
# paths to your cluster, then: sbatch tools/slurm_fit.sh fits/NAME/fit.json
#
# One rank per node, each using every core of its node through its threads
# (sootfit's forward runs are single-threaded and run side by side), so that
# rank 0's dispatch thread is one of few. Rank 0 runs the optimiser and writes
# the report; the evaluation cache lives in the fit's folder, which must be on
# a file system every rank's node can reach (rank 0 alone writes to it).
#
#SBATCH --job-name=sootfit-fit
#SBATCH --nodes=8
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=sootfit-fit-%j.log
#SBATCH --requeue
set -euo pipefail
config=${1:?usage: sbatch tools/slurm_fit.sh FIT_CONFIG}
root=${SOOTFIT_ROOT:-$SLURM_SUBMIT_DIR}
# module load openmpi   # where the cluster's Open MPI comes as a module

# --bind-to none: a rank's threads may use all the cores Slurm gave it.
# After a node failure or a time-out, the same command (sbatch again, or the
# requeue above) replays the finished runs from the cache and goes on.
# Where srun cannot start Open MPI programs, use instead:
#   mpirun --bind-to none "$root/build/sootfit" fit "$config" -j "$SLURM_CPUS_PER_TASK"
srun --mpi=pmix --cpu-bind=none "$root/build/sootfit" fit "$config" -j "$SLURM_CPUS_PER_TASK"
