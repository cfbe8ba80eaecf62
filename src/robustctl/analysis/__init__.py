"""Analysis tools: metrics on batches, LTI design (python-control), linearisation, equivalent control, Filippov."""
