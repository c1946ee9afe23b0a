"""HTTP routes, one module per what they serve: surfaces (CRUD), evaluation, products, jobs, health; none imports another."""
