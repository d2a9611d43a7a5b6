# Bad input: an empty file (only this comment).
