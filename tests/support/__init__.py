"""What the tests share: subjects of the paper, generated files and courses, reference solvers,
databases, people of the HTTP and service tests, real servers and the browser's site.

Test modules import from here (`from support.writers import write_fit`: pytest puts `tests/`
on the path); none imports another test module or a conftest.
"""
