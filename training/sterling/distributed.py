"""Training on more than one process or machine: `train` under `torchrun` (DistributedDataParallel).

    torchrun --standalone --nproc_per_node 2 -m sterling train SHARDS --out RUN              # one machine
    torchrun --nnodes 2 --node_rank R --master_addr HOST --master_port 29500 \\
             --nproc_per_node 1 -m sterling train SHARDS --out RUN                          # two machines

Each rank reads its share of the shards (every world_size-th shard file, so a rank never loads the
others' data), takes batch_size / world_size samples per step, an epoch is (all samples) //
batch_size steps as in one process (a rank with fewer samples than its share of the epoch goes
through them again: give the ranks shards of similar size), and the loss is computed on the
*global* batch: the projector outputs are all-gathered with autograd, so VICReg's variance and
covariance terms see the same batch size as one process with batch_size would. DDP averages the
gradients (each rank's share of the global loss's gradient, times world_size from the gathers'
backward, divided by world_size). What still differs from one process: the ranks draw their own
patches and augmentations, and on CPU BatchNorm uses each rank's statistics (SyncBatchNorm is
CUDA-only in torch 1.13; it is used when training on CUDA). gloo on CPU, NCCL with CUDA. Rank 0
logs, validates and writes the run folder; the IPT min-max statistics are reduced over all ranks.
"""
import glob
import os

import numpy as np
import torch


class Ranks:
    """This process's place among the training processes (world 1 without torchrun)."""

    def __init__(self):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.backend = None

    @property
    def distributed(self):
        return self.world > 1

    @property
    def main(self):
        return self.rank == 0

    def start(self, device):
        """Joins the process group (torchrun's env://); returns the device this rank trains on."""
        if not self.distributed:
            return device
        import torch.distributed as dist

        if device.type == "cuda":
            device = torch.device("cuda", self.local_rank)
            torch.cuda.set_device(device)
        self.backend = "nccl" if device.type == "cuda" else "gloo"
        if not dist.is_initialized():
            dist.init_process_group(self.backend)
        return device

    def stop(self):
        if self.distributed:
            import torch.distributed as dist

            if dist.is_initialized():
                dist.barrier()
                dist.destroy_process_group()

    def share(self, paths):
        """This rank's shards: every world-th of all the shard folders under `paths` (sorted). A rank
        without a shard is an error naming the count (fewer shards than ranks)."""
        if not self.distributed:
            return list(paths)
        shards = []
        for p in paths:
            if p.rstrip("/").endswith(".shard"):
                shards.append(p)
            else:
                shards += sorted(glob.glob(os.path.join(p, "**", "*.shard"), recursive=True))
        mine = shards[self.rank::self.world]
        if not mine:
            raise ValueError(f"train: {len(shards)} shard(s) in {', '.join(paths)} for {self.world} ranks: "
                             "each rank needs at least one (run fewer processes)")
        return mine

    def reduce_stats(self, stats):
        """IPT (min, max) per stream over every rank's data."""
        if not self.distributed:
            return stats
        import torch.distributed as dist

        out = {}
        for k, (lo, hi) in stats.items():
            t_lo, t_hi = torch.from_numpy(np.array(lo, np.float64)), torch.from_numpy(np.array(hi, np.float64))
            dist.all_reduce(t_lo, op=dist.ReduceOp.MIN)
            dist.all_reduce(t_hi, op=dist.ReduceOp.MAX)
            out[k] = (t_lo.numpy().astype(np.asarray(lo).dtype), t_hi.numpy().astype(np.asarray(hi).dtype))
        return out

    def sum_int(self, n):
        if not self.distributed:
            return n
        import torch.distributed as dist

        t = torch.tensor([n], dtype=torch.int64)
        dist.all_reduce(t, op=dist.ReduceOp.SUM)
        return int(t.item())

    def gather(self, t):
        """All ranks' `t` concatenated along dim 0, with gradients flowing back to each rank's part."""
        if not self.distributed or t is None:
            return t
        import torch.distributed.nn.functional as dnn

        return torch.cat(dnn.all_gather(t), dim=0)

    def wrap(self, model, device):
        """DistributedDataParallel around `model` (SyncBatchNorm first on CUDA)."""
        if not self.distributed:
            return model
        from torch.nn.parallel import DistributedDataParallel

        if device.type == "cuda":
            model = torch.nn.SyncBatchNorm.convert_sync_batchnorm(model)
        # Buffers (BatchNorm statistics) are not broadcast: rank 0 validates between epochs while the
        # others wait, and a broadcast in forward would pair with nothing.
        return DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None,
                                       broadcast_buffers=False)
