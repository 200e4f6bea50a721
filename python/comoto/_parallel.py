"""Trials run here, on a Dask ``LocalCluster`` of this machine's cores, or on an existing Dask
cluster, with the same results for the same seed wherever they run."""

import logging
import threading


def isolated(function, *args):
    """``function(*args)`` on a thread of its own. Each thread keeps its last Clarabel solver for
    the next subproblem of the same structure, and a reused solver keeps the scaling of the data it
    was built on (a 1e-11 difference); a fresh thread makes a trial's results independent of the
    trials run before it, so that a run's results do not depend on how trials were scheduled."""
    outcome = {}

    def call():
        try:
            outcome["value"] = function(*args)
        except BaseException as error:  # re-raised in the caller's thread
            outcome["error"] = error

    thread = threading.Thread(target=call)
    thread.start()
    thread.join()
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def run_tasks(function, shared, tasks, jobs=1, scheduler=None):
    """Yield ``(task, outcome)`` for each of ``tasks`` (tuples of arguments) as it finishes;
    ``outcome()`` returns ``function(shared, *task)`` or raises what it raised.

    With ``jobs`` 1 and no ``scheduler``, the tasks run one after the other in this process.
    Otherwise they go to Dask: to the cluster at ``scheduler`` (``"tcp://HOST:PORT"``), or to a
    ``LocalCluster`` of ``jobs`` single-threaded worker processes. ``shared`` (picklable) is sent
    to every worker once."""
    if jobs <= 1 and scheduler is None:
        for task in tasks:
            yield task, lambda task=task: isolated(function, shared, *task)
        return
    from dask.distributed import Client, LocalCluster, as_completed

    if scheduler is None:
        # The dashboard on a free port, so that two runs on one machine do not collide; the
        # workers' logs silenced (a trial's error comes back as its failure; a worker's heartbeat
        # racing the scheduler's shutdown is no error).
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL)
        client = Client(cluster)
    else:
        cluster, client = None, Client(scheduler)
    try:
        everywhere = client.scatter(shared, broadcast=True)
        futures = {client.submit(isolated, function, everywhere, *task, pure=False): task for task in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
