"""Job-completion webhooks: ``signature`` (how a delivery is signed and checked), ``address``
(where one may go), ``deliver`` (sending, retried and recorded).

Nothing is imported here: ``signature`` and ``address`` are standard library only, and the client
SDK and the settings import them without pulling in ``deliver``'s HTTP and database stack.
"""
