-- spinaxis schema: a prediction run names the job of the runner that stored it.
-- Forward-only: never edit this file once it has landed.
--
-- A prediction job stores its run, then its own end, in two transactions. A process
-- killed between the two left the run stored and the job running, and the next start
-- marked the job failed ("interrupted: submit it again"): its client lost the run's id and
-- a second submission stored the same run twice. The run now keeps the id of the job that
-- stored it (NULL: a run stored by a nightly job, the command line, or before this
-- column), so that the start's recovery ends such a job succeeded with its run.

ALTER TABLE prediction_runs ADD COLUMN work_job_id TEXT;

CREATE UNIQUE INDEX prediction_runs_work_job
    ON prediction_runs (work_job_id) WHERE work_job_id IS NOT NULL;
