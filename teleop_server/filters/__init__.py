"""The stages along time every robot's pipeline shares, after its retargeting:

- `continuous`: each value unwrapped along time (`numpy.unwrap`, one sample a call);
- `value_filter`: the filters on the output values by name (`FilterSettings`, `make_filter`):
  the moving average of thesis eq. 4.13, the One Euro filter, none;
- `one_euro`: the One Euro filter and its parameters.
"""
