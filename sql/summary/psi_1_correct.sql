-- psi_1: macro, one value per (frequency, count); eq. 8.4 times |D|: the correct predictions a count implies.
create or replace macro psi_1_correct(freq, cnt) as
    case when cnt < freq then cnt else greatest(0, 2 * freq - cnt) end
