#!/usr/bin/env bash
# An example SLURM job array over the members of a sweep (docs/sweeps.md).
#
#   bedsim sweep configs/sweeps/fig13_uniform.yaml --list      # how many members: N
#   jid=$(sbatch --parsable --wrap "bedsim sweep configs/sweeps/fig13_uniform.yaml --prepare")
#   sbatch --array=0-39 --dependency=afterok:$jid scripts/slurm_array.sh \
#          configs/sweeps/fig13_uniform.yaml
#   bedsim analyze configs/sweeps/fig13_uniform.yaml -o out/fig13    # when all are done
#
# Each task runs exactly one member: `bedsim sweep` reads $SLURM_ARRAY_TASK_ID
# (or $PBS_ARRAY_INDEX under PBS). A task that is resubmitted skips a member
# that is complete, resumes one that was killed or timed out from its last
# checkpoint, and reruns one whose stored case is not the member's. The
# --prepare job builds the shared bed first; without it the first task builds
# it and the others wait on its lock.
#
#SBATCH --job-name=bedsim-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --signal=TERM@120      # two minutes before the limit: checkpoint, exit 75
#SBATCH --output=bedsim-sweep-%A_%a.log
set -euo pipefail
sweep=${1:?usage: sbatch --array=0-N scripts/slurm_array.sh SWEEP.yaml}
# one thread per task: numba and the BLAS would otherwise each take every core
export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1
exec bedsim sweep "$sweep" --quiet
