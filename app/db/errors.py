"""Errors of the storage layer that callers act on (the API maps them to problem details)."""

from __future__ import annotations


class StorageError(Exception):
    """Base of the errors ``app.db`` raises on purpose."""


class IdempotencyKeyTakenError(StorageError):
    """Another job of the tenant already holds this idempotency key (a concurrent retry won the
    race). The session has been rolled back; look the job up with
    ``find_job_by_idempotency_key`` and answer with it."""

    def __init__(self, tenant: str, key: str) -> None:
        super().__init__(f"tenant {tenant!r} already has a job with idempotency key {key!r}")
        self.tenant = tenant
        self.key = key


class DomainExistsError(StorageError):
    """A registered domain with this id exists already. The session has been rolled back."""

    def __init__(self, domain_id: str) -> None:
        super().__init__(f"domain {domain_id!r} is already registered")
        self.domain_id = domain_id


class DomainNotOwnedError(StorageError):
    """A shared domain may be deleted or changed only by the tenant that registered it."""

    def __init__(self, domain_id: str, action: str = "delete") -> None:
        super().__init__(f"domain {domain_id!r} was shared by another tenant; only that "
                         f"tenant's admins can {action} it")
        self.domain_id = domain_id


class DomainVersionConflictError(StorageError):
    """The domain's newest version is not the one the update was made on (a stale
    ``If-Match``, or a concurrent update took the next number). The session has been rolled
    back."""

    def __init__(self, domain_id: str, detail: str) -> None:
        super().__init__(f"domain {domain_id!r} {detail}; read it again (GET) and send the "
                         "change made on its newest version")
        self.domain_id = domain_id


class JobNotFoundError(StorageError):
    """History was added for a job id that does not exist."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"job {job_id!r} not found")
        self.job_id = job_id


class SeqTakenError(StorageError):
    """A concurrent append took the ``seq`` a history row was given: the transaction is spoilt,
    and the write should run again in a new one."""

    def __init__(self, job_id: str) -> None:
        super().__init__(f"a concurrent append to job {job_id!r} took the next seq")
        self.job_id = job_id
