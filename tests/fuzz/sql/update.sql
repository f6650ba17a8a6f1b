UPDATE campaign SET name = 'x';
