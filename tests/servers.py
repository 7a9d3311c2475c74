"""Real servers for the tests and the benchmark: a throwaway PostgreSQL and a local Dask cluster.

Both listen on 127.0.0.1 only (PostgreSQL also on a unix socket in its own folder), on free
ports, and are stopped and removed by :meth:`close` (the pytest fixtures always call it). The
Dask cluster can speak TLS with certificates from a throwaway CA (:func:`make_certificates`,
made with the ``openssl`` command line).
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def free_port() -> int:
    """Return a TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Postgres:
    """A PostgreSQL cluster made by ``initdb`` in a temporary folder owned by ``postgres``.

    ``initdb`` refuses root, so the server runs as the ``postgres`` user (``runuser``); it
    trusts connections from 127.0.0.1 and its socket folder only.

    Parameters
    ----------
    fsync : bool
        Keep PostgreSQL's durable writes (the benchmark); the tests turn them off.

    """

    def __init__(self, fsync: bool = False):
        found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
        if not found:
            raise RuntimeError("PostgreSQL is not installed: make postgres (apt-get install "
                               "postgresql)")
        self.bin = Path(found[-1]).parent
        user = pwd.getpwnam("postgres")
        self.folder = Path(tempfile.mkdtemp(prefix="autograder-pg-"))
        os.chown(self.folder, user.pw_uid, user.pw_gid)
        self.data = self.folder / "data"
        self.port = free_port()
        self._as_postgres([self.bin / "initdb", "-D", self.data, "-U", "postgres",
                           "-A", "trust", "-E", "UTF8", "--no-sync", "--no-instructions"])
        options = (f"-c listen_addresses=127.0.0.1 -p {self.port} -k {self.folder} "
                   f"-c fsync={'on' if fsync else 'off'} -c max_connections=50")
        self._as_postgres([self.bin / "pg_ctl", "-D", self.data, "-l", self.folder / "log",
                           "-o", options, "-w", "-t", "60", "start"])

    def _as_postgres(self, command):
        subprocess.run(["runuser", "-u", "postgres", "--", *map(str, command)], check=True,
                       capture_output=True, cwd=self.folder)

    def url(self, database: str = "postgres") -> str:
        """Return the SQLAlchemy URL of ``database`` on this server."""
        return f"postgresql+psycopg2://postgres@127.0.0.1:{self.port}/{database}"

    def sql(self, statement: str, database: str = "postgres"):
        """Run one statement (autocommit) and return its rows (if any)."""
        import psycopg2

        con = psycopg2.connect(host="127.0.0.1", port=self.port, user="postgres",
                               dbname=database)
        try:
            con.autocommit = True
            with con.cursor() as cur:
                cur.execute(statement)
                return cur.fetchall() if cur.description else []
        finally:
            con.close()

    def create_database(self, name: str) -> str:
        """Create an empty database; return its URL."""
        self.sql(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def create_password_database(self, name: str, user: str, password: str) -> str:
        """Create a database owned by a new role that must give its password (SCRAM, checked
        before the server's trust rules); return its URL, password included."""
        self.sql(f"CREATE ROLE \"{user}\" LOGIN PASSWORD '{password}'")
        self.sql(f'CREATE DATABASE "{name}" OWNER "{user}"')
        hba = self.data / "pg_hba.conf"
        rules = hba.read_text(encoding="utf-8")
        stat = hba.stat()
        hba.write_text(f"host all {user} 127.0.0.1/32 scram-sha-256\n{rules}", encoding="utf-8")
        os.chown(hba, stat.st_uid, stat.st_gid)
        self._as_postgres([self.bin / "pg_ctl", "-D", self.data, "reload"])
        return f"postgresql+psycopg2://{user}:{password}@127.0.0.1:{self.port}/{name}"

    def close(self):
        """Stop the server at once and remove its folder."""
        try:
            self._as_postgres([self.bin / "pg_ctl", "-D", self.data, "-m", "immediate", "-w",
                               "stop"])
        except subprocess.CalledProcessError:
            pass
        shutil.rmtree(self.folder, ignore_errors=True)


def make_certificates(folder: Path, names=("node", "client", "stranger")) -> dict:
    """Make a throwaway CA and a certificate for each name, signed by it, in ``folder``.

    The last name's certificate is self-signed instead (a machine the CA does not know).
    Returns name -> ``(certificate, key)`` paths, and ``"ca"`` -> the CA's certificate.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def openssl(*args):
        subprocess.run(["openssl", *args], check=True, capture_output=True, cwd=folder)

    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
            "ca.pem", "-days", "2", "-subj", "/CN=autograder test CA")
    (folder / "san.ext").write_text("subjectAltName=IP:127.0.0.1\n", encoding="ascii")
    out = {"ca": folder / "ca.pem"}
    for index, name in enumerate(names):
        if index == len(names) - 1:
            openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key",
                    "-out", f"{name}.pem", "-days", "2", "-subj", f"/CN={name}")
        else:
            openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key", "-out",
                    f"{name}.csr", "-subj", f"/CN={name}")
            openssl("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                    "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile",
                    "san.ext")
        out[name] = (folder / f"{name}.pem", folder / f"{name}.key")
    return out


def tls_environment(ca: Path, certificate: Path, key: Path) -> dict:
    """Return the environment variables that give a Dask client its TLS credentials."""
    return {"DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(ca),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(certificate),
            "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(key),
            "DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION": "True"}


class DaskCluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1.

    Each worker has one thread and one process (``--nworkers 1 --nthreads 1``) and no
    nanny, so a SIGKILL of its pid ends that worker for good (as a machine that goes away).

    Parameters
    ----------
    workers : int
        How many workers to start now (:meth:`add_worker` starts more).
    tls : dict, optional
        From :func:`make_certificates`: the scheduler and the workers speak TLS with the
        ``"node"`` certificate and accept only peers the CA signed; :attr:`client_tls` is
        the client's environment.

    """

    def __init__(self, workers: int = 2, tls: dict | None = None):
        self.folder = Path(tempfile.mkdtemp(prefix="autograder-dask-"))
        os.chmod(self.folder, 0o755)
        self.port = free_port()
        self.tls_flags, self.client_tls = [], {}
        if tls:
            self.tls_flags = ["--tls-ca-file", str(tls["ca"]), "--tls-cert", str(tls["node"][0]),
                              "--tls-key", str(tls["node"][1])]
            self.client_tls = tls_environment(tls["ca"], *tls["client"])
        self.address = f"{'tls' if tls else 'tcp'}://127.0.0.1:{self.port}"
        self.log = open(self.folder / "log", "ab")  # noqa: SIM115 - closed in close()
        self.scheduler = subprocess.Popen(
            [BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", str(self.port),
             "--no-dashboard", "--no-show", *(["--protocol", "tls"] if tls else []),
             *self.tls_flags],
            stdout=self.log, stderr=self.log, env=self._env(), start_new_session=True)
        self.workers = []
        for _ in range(workers):
            self.add_worker()
        self.wait_for(workers)

    @staticmethod
    def _env():
        env = {k: v for k, v in os.environ.items() if not k.startswith("COURSECHECK_")}
        env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
        env["DASK_DISTRIBUTED__WORKER__DAEMON"] = "False"
        return env

    def add_worker(self, prefix=(), name=None) -> subprocess.Popen:
        """Start one more worker (``prefix``: e.g. ``setpriv`` arguments); return it."""
        name = name or f"w{len(self.workers)}"
        local = self.folder / name
        local.mkdir()
        os.chmod(local, 0o777)
        proc = subprocess.Popen(
            [*map(str, prefix), str(BIN / "dask"), "worker", self.address, "--host",
             "127.0.0.1", "--nthreads", "1", "--nworkers", "1", "--no-nanny",
             "--no-dashboard", "--name", name, "--local-directory", str(local),
             "--death-timeout", "60", *self.tls_flags],
            stdout=self.log, stderr=self.log, env=self._env(), start_new_session=True,
            cwd="/")
        self.workers.append(proc)
        return proc

    def wait_for(self, count: int, timeout: float = 120):
        """Wait until ``count`` workers are connected."""
        from distributed import Client
        from distributed.security import Security

        security = None
        if self.client_tls:
            env = self.client_tls
            security = Security(tls_ca_file=env["DASK_DISTRIBUTED__COMM__TLS__CA_FILE"],
                                tls_client_cert=env["DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT"],
                                tls_client_key=env["DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY"],
                                require_encryption=True)
        with Client(self.address, timeout=60, set_as_default=False,
                    security=security) as client:
            if count:
                client.wait_for_workers(count, timeout=timeout)

    def close(self):
        """Stop every worker and the scheduler; remove the folder."""
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        # A worker still closing its jails may linger; its jails die with it (bwrap
        # --die-with-parent), so a few seconds are enough before SIGKILL.
        deadline = time.monotonic() + 5
        for proc in [*self.workers, self.scheduler]:
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self.log.close()
        shutil.rmtree(self.folder, ignore_errors=True)
