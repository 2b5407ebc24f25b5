-- psi_1: macro, one value per (frequency, count); eq. 8.4 times |D|: the correct predictions a count implies.
-- build: view, schema internal
create or replace macro {{ this }}(freq, cnt) as
    case when cnt < freq then cnt else greatest(0, 2 * freq - cnt) end
