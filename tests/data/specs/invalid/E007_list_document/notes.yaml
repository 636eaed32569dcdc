# a list is not a spec document
- x
- y
