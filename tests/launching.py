"""Starting scripts/launch.sh from a test."""
import os
import signal
import subprocess


def _default_sigint():
    # a shell ignores SIGINT in what it starts in the background (`pytest ... &`), and bash cannot trap a
    # signal that was ignored on entry: give launch.sh the default disposition so the tests' SIGINT reaches it
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def launch(root, *args, domain, extra_env=None, **kw):
    """scripts/launch.sh --quiet ARGS on ROS_DOMAIN_ID ``domain``, stdout/stderr piped, text mode."""
    env = dict(os.environ, HIPPO_SKIP_SETUP="1", ROS_DOMAIN_ID=str(domain), **(extra_env or {}))
    return subprocess.Popen([os.path.join(root, "scripts", "launch.sh"), "--quiet", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint, **kw)


def stop(p, timeout=60):
    """SIGTERM a launch.sh still running (a failed test must not leave a run behind)."""
    if p.poll() is not None:
        return
    p.send_signal(signal.SIGTERM)
    try:
        p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
