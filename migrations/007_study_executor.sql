-- Issue 16. A sweep or replacement study is computed on the worker threads ('local') or as Slurm
-- job arrays ('slurm'), chosen when it is created. For a Slurm one, `slurm` holds its spool (the
-- directory of its frozen job and task results, docs/slurm.md) once made, and the array's task
-- states as last seen (a JSON object), so that a restarted server carries on with the same spool.
ALTER TABLE studies ADD COLUMN executor TEXT NOT NULL DEFAULT 'local'
    CHECK (executor IN ('local', 'slurm'));
ALTER TABLE studies ADD COLUMN slurm TEXT;
