"""The compiler: checked spec project -> resolved IR -> generated plan package."""
