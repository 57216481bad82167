"""Tools beside the product: the paper's experiment harness and the map generators.

Nothing in the product (``tcfpp_core``, ``services``, ``api``, ``worker``, ``cli``) imports
this package; it imports the product.
"""
